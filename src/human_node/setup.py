from setuptools import find_packages, setup

package = "human_node"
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
    description="human: the simplified human receiver of the hand-over (thesis 2.4, 3.7.1): its hand poster and the take.",
    license="Apache-2.0",
    entry_points={"console_scripts": [f"{package} = {package}.node:main"]},
)
