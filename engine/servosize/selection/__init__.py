"""servosize.selection."""
