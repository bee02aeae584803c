# Exports the package's Python library (src/tycho_aruco) to catkin; not for direct use.
from setuptools import setup

from catkin_pkg.python_setup import generate_distutils_setup

setup(**generate_distutils_setup(packages=['tycho_aruco'], package_dir={'': 'src'}))
