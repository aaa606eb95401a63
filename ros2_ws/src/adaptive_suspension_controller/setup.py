# The metadata (name, version, maintainer, licence) is in setup.cfg; here the files and entry points.
from glob import glob

from setuptools import find_packages, setup

share, index = 'share/adaptive_suspension_controller', 'share/ament_index/resource_index/packages'
setup(packages=find_packages(exclude=['test']),
      data_files=[(index, ['resource/adaptive_suspension_controller']), (share, ['package.xml'])]
                  + [(share + '/config', glob('config/*.yaml'))],
      entry_points={'console_scripts': ['controller = adaptive_suspension_controller.controller_node:main',
                                       'monitor = adaptive_suspension_controller.monitor_node:main']})
