"""pliant.geometry"""
