"""servosize.electrical."""
