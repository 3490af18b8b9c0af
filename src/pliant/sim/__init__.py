"""pliant.sim"""
