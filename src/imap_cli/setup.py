from setuptools import find_packages, setup

package = "imap_cli"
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
    description="The imap command line (ros2 service call / topic echo / launch, for this graph)",
    license="Apache-2.0",
    entry_points={"console_scripts": ["imap = imap_cli.main:main"]},
)
