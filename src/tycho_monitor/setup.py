# Exports the package's Python library (src/tycho_monitor) to catkin; not for direct use.
from setuptools import setup

from catkin_pkg.python_setup import generate_distutils_setup

setup(**generate_distutils_setup(packages=['tycho_monitor'], package_dir={'': 'src'}))
