"""Replay a robot log: the operator's commands, the recorded motion and the identified plant."""
