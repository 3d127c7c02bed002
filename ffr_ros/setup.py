from setuptools import find_packages, setup

package_name = 'ffr_ros'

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
    description='What every ROS 2 node of the flexible-spacecraft bench shares: topic names, QoS, tick stamps, message conversions, the CDR wire encoding, parameter declarations, node process start-up and shutdown, and the helpers that start bench processes.',
    license='Apache-2.0',
)
