"""Bring-up of the suspension stack: in-process closed loop, scenarios, recorder, tools."""
