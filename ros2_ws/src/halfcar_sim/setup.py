# The metadata (name, version, maintainer, licence) is in setup.cfg; here the files and entry points.
from glob import glob

from setuptools import find_packages, setup

share, index = 'share/halfcar_sim', 'share/ament_index/resource_index/packages'
setup(packages=find_packages(exclude=['test']),
      data_files=[(index, ['resource/halfcar_sim']), (share, ['package.xml'])]
                  + [(share + '/config', glob('config/*.yaml'))],
      entry_points={'console_scripts': ['halfcar_sim = halfcar_sim.sim_node:main']})
