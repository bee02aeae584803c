# The calibration a camera's transformer maps pixels with, latched on <camera>/calibration and sent
# again when the file changes: a recorded experiment says which calibration made its poses.
Header header    # stamp: when the transformer took it into use
string path      # the file it was read from
string yaml      # the keys in force (the file's, overridden by private parameters of the same names), YAML
