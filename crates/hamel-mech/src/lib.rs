// hamel-mech
