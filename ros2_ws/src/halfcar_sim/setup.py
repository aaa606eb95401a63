from glob import glob

from setuptools import find_packages, setup

package_name = 'halfcar_sim'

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
    description='Half-car plant of the adaptive-suspension paper: RK4 core and simulator node.',
    license='Apache-2.0',
    tests_require=['pytest'],
    entry_points={
        'console_scripts': [
            'halfcar_sim = halfcar_sim.sim_node:main',
        ],
    },
)
