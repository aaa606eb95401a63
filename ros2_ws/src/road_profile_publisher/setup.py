from glob import glob

from setuptools import find_packages, setup

package_name = 'road_profile_publisher'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', glob('config/*.yaml')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='Adaptive suspension maintainers',
    maintainer_email='maintainers@adaptive-suspension.org',
    description='Road profiles as functions of distance and a node publishing the road input.',
    license='Apache-2.0',
    tests_require=['pytest'],
    entry_points={
        'console_scripts': [
            'road_profile_publisher = road_profile_publisher.road_node:main',
        ],
    },
)
