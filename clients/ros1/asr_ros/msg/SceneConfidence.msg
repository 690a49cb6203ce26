# The best confidence of a scene category so far, and whether its required scene is met.
string category
float64 confidence
