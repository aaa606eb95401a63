# The metadata (name, version, maintainer, licence) is in setup.cfg; here the files and entry points.
from glob import glob

from setuptools import find_packages, setup

share, index = 'share/road_profile_publisher', 'share/ament_index/resource_index/packages'
setup(packages=find_packages(exclude=['test']),
      data_files=[(index, ['resource/road_profile_publisher']), (share, ['package.xml'])]
                  + [(share + '/config', glob('config/*.yaml'))],
      entry_points={'console_scripts': ['road_profile_publisher = road_profile_publisher.road_node:main']})
