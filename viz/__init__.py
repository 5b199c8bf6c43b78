"""ballbot.viz"""
