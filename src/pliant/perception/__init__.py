"""pliant.perception"""
