"""Accuracy-cost studies shipped with wavecouple (``wavecouple study NAME``; see cases/study/__init__.py)."""
