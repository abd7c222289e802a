from setuptools import find_packages, setup

package = "imap_core"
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
    description="The ROS-free core of IMAP: mesh checks, mass properties, pose math, friction cones, named errors",
    license="Apache-2.0",
)
