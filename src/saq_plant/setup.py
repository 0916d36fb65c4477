"""saq_plant: ament_python package, also pip-installable (see docs/getting-started.md, "Repository layout")."""
from setuptools import find_packages, setup

package_name = 'saq_plant'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test', 'tests']),
    # data files shipped inside the Python packages (e.g. saq_plant/data/*.yaml)
    package_data={'': ['*.yaml', '*.yml', '*.csv', '*.json', '*.txt']},
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        # pip ignores setup.cfg's install_scripts: ship `ros2 run` launchers too.
        ('lib/' + package_name, ['lib_scripts/plant']),
    ],
    install_requires=['numpy>=1.24', 'scipy>=1.10', 'pyyaml>=6'],
    python_requires='>=3.10',
    zip_safe=False,
    maintainer='SAQ maintainers',
    maintainer_email='saq@example.com',
    description='2-DOF quarter-car plant node with semi-active dampers (Rengarajan 1991).',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'plant = saq_plant.launch:plant',
        ],
    },
)
