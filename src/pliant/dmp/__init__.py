"""pliant.dmp"""
