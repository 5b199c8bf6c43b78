# The README's two commands live here; both bootstrap .venv on a fresh machine.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
REPORT_DIR ?= out/report

.PHONY: test report lint venv clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e '.[dev]'
	touch $(STAMP)

venv: $(STAMP)

test: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/pytest -q

lint: $(STAMP)
	$(BIN)/ruff check .

# Until the validation harness exists the report is the thesis's Fig 4.3 scenario, simulated
# standalone, with its trajectory, summary, plots and Rerun recording.
report: $(STAMP)
	$(BIN)/ballbot simulate --engine standalone --variant ball_yaw --controller id3d \
		--reference circle --amplitude 10 --period 5 --t-setup 10 --duration 60 \
		--kp 1000 --kd 200 --kp-yaw 100 --kd-yaw 50 --out $(REPORT_DIR) --rrd $(REPORT_DIR)/fig4_3.rrd

clean:
	rm -rf $(VENV) out .pytest_cache .ruff_cache
