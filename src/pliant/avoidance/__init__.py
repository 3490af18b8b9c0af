"""pliant.avoidance"""
