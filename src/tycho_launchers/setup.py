# Exports the package's Python library (src/tycho_launchers) to catkin; not for direct use.
from setuptools import setup

from catkin_pkg.python_setup import generate_distutils_setup

setup(**generate_distutils_setup(packages=['tycho_launchers'], package_dir={'': 'src'}))
