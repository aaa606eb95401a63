# The metadata (name, version, maintainer, licence) is in setup.cfg; here the files and entry points.
from glob import glob

from setuptools import find_packages, setup

share, index = 'share/suspension_bringup', 'share/ament_index/resource_index/packages'
setup(packages=find_packages(exclude=['test']),
      data_files=[(index, ['resource/suspension_bringup']), (share, ['package.xml'])]
                  + [(share + '/scenarios', glob('scenarios/*.yaml')), (share + '/config', glob('config/*.xml')),
                     (share + '/layouts', glob('layouts/*.json'))],
      entry_points={'console_scripts': ['recorder = suspension_bringup.recorder_node:main',
                                       'run_scenario = suspension_bringup.runner:main',
                                       'echo = suspension_bringup.echo:main',
                                       'compare = suspension_bringup.compare:main',
                                       'live_view = suspension_bringup.live_view:main']})
