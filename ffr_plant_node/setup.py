from setuptools import find_packages, setup

package_name = 'ffr_plant_node'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='ffr bench team',
    maintainer_email='ffr-bench@example.com',
    description='ROS 2 node of the flexible-spacecraft bench that integrates the flexible multibody plant, emulates its sensors, publishes its states and checks the torque commands it applies.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'ffr_plant_node = ffr_plant_node.plant_node:main',
        ],
    },
)
