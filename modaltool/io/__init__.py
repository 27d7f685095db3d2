"""Readers and writers: UFF (via pyuff) and CSV (via pandas), converted to FRFSet in one place."""
