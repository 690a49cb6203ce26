# Met when one of the categories is recognized at min_confidence or more.
string[] categories
float64 min_confidence
