"""Collecting demonstrations: the JSONL dataset, recorded demo folders and the simulated demonstrator."""
