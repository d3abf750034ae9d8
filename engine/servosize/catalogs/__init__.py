"""servosize.catalogs."""
