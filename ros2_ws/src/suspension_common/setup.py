# The metadata (name, version, maintainer, licence) is in setup.cfg; here the files and entry points.
from setuptools import find_packages, setup

share, index = 'share/suspension_common', 'share/ament_index/resource_index/packages'
setup(packages=find_packages(exclude=['test']),
      data_files=[(index, ['resource/suspension_common']), (share, ['package.xml'])])
