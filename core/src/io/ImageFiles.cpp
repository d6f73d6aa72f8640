// Image files (OpenEXR / PNG) for image sets: filled in by ImageSet.
