// hamel-sym
