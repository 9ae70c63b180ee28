"""Benchmarks: ``vrr bench NAME`` commands that print and save tables and plots."""
