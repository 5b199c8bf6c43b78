"""ballbot.validation"""
