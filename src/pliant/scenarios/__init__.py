"""pliant.scenarios"""
