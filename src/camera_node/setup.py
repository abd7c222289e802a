from setuptools import find_packages, setup

package = "camera_node"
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
    description="camera: the wrist depth camera (thesis 5.2.3), simulated by ray casting the world.",
    license="Apache-2.0",
    entry_points={"console_scripts": [f"{package} = {package}.node:main"]},
)
