"""saq_sweep: ament_python package, also pip-installable (see docs/getting-started.md, "Repository layout")."""
from setuptools import find_packages, setup

package_name = 'saq_sweep'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test', 'tests']),
    # data files shipped inside the Python packages (e.g. saq_plant/data/*.yaml)
    package_data={'': ['*.yaml', '*.yml', '*.csv', '*.json', '*.txt', '*.xml']},
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        # pip ignores setup.cfg's install_scripts: ship `ros2 run` launchers too.
        ('lib/' + package_name, ['lib_scripts/sweep', 'lib_scripts/road', 'lib_scripts/replay', 'lib_scripts/live']),
    ],
    install_requires=[
        'numpy>=1.24',
        'scipy>=1.15',  # scipy.stats.qmc.LatinHypercube(rng=)
        'pyyaml>=6',
        'matplotlib>=3.6',
        'mcap>=1.1',
        'zstandard>=0.19',
        'lz4>=4',
        'mcap-ros2-support>=0.5',
        'rosbags>=0.9.20',
        'tqdm>=4.60',
        'distributed>=2024.1',
        'cloudpickle>=2.0',  # saq_sweep.runs.forkmap (also Dask's)
        'foxglove-sdk>=0.30',
        'casadi>=3.6',  # saq bound (IPOPT)
        'saq_plant',
        'saq_controller',
    ],
    python_requires='>=3.10',
    zip_safe=False,
    maintainer='SAQ maintainers',
    maintainer_email='saq@example.com',
    description='Shaker-rig style base-excitation sweep, MCAP recording/replay and '
                'transmissibility analysis for SAQ.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'sweep = saq_sweep.launch:sweep',
            'road = saq_sweep.launch:road',
            'replay = saq_sweep.launch:replay',
            'live = saq_sweep.launch:live',
            'saq = saq_sweep.launch:saq',
        ],
    },
)
