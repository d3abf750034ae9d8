"""servosize.batch."""
