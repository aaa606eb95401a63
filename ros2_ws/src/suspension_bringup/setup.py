from glob import glob

from setuptools import find_packages, setup

package_name = 'suspension_bringup'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/scenarios', glob('scenarios/*.yaml')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='Adaptive suspension maintainers',
    maintainer_email='maintainers@adaptive-suspension.org',
    description='Bring-up of the suspension stack: closed loop, scenarios, recorder, tools.',
    license='Apache-2.0',
    tests_require=['pytest'],
    entry_points={
        'console_scripts': [
            'recorder = suspension_bringup.recorder_node:main',
            'run_scenario = suspension_bringup.runner:main',
            'echo = suspension_bringup.echo:main',
            'compare = suspension_bringup.compare:main',
        ],
    },
)
