from setuptools import find_packages, setup

package_name = 'ffr_bag'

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
    description='Bags of the flexible-spacecraft bench: the recorder (raw CDR into rosbag2 MCAP), bag reading, replay of a bag with its timing, and the run summary (bag to results) for the run scripts.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'ffr_recorder = ffr_bag.recorder:main',
            'ffr_replay = ffr_bag.replay:main',
        ],
    },
)
