// hamel
