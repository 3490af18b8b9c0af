"""pliant.analysis"""
