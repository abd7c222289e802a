from setuptools import find_packages, setup

package = "imap_robots"
setup(
    name=package,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{package}"]),
        (f"share/{package}", ["package.xml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    description="Robot models for IMAP: PA10-6C, Neobotix-class base, Jido gripper, Barrett BH8",
    license="Apache-2.0",
    entry_points={"console_scripts": ["imap_urdf = imap_robots.urdf:main"]},
)
