"""pliant.robot"""
