"""The physics of the model: constitutive laws (one function per paper equation), Table 1, rheology, boundary kinds.

Pure numpy: nothing here knows of meshes or of the iteration.
"""
