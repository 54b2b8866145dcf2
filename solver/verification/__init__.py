"""Exact solutions (layers, manufactured Stokes) and the layer problems that the verification tests solve."""
