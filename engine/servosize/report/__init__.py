"""servosize.report."""
