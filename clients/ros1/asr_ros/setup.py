# The asr_ros Python package for catkin (catkin_python_setup); not for pip.
from catkin_pkg.python_setup import generate_distutils_setup
from setuptools import setup

setup(**generate_distutils_setup(packages=["asr_ros"], package_dir={"": "src"}))
