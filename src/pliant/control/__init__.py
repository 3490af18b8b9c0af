"""pliant.control"""
