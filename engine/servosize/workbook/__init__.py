"""servosize.workbook."""
