"""ballbot.mjcf"""
