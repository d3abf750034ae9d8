"""servosize.motion."""
