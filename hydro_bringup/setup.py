"""ament_python package hydro_bringup: thin rclpy nodes over the hydro core library (src/hydro)."""

from pathlib import Path

from setuptools import setup

PACKAGE = "hydro_bringup"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=[PACKAGE],
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/config", ["config/fastdds.xml"]),
        (f"share/{PACKAGE}/live", ["live/index.html"]),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="hydro developers",
    maintainer_email="hydro@example.invalid",
    description=Path("package.xml").read_text().split("<description>")[1].split("</description>")[0],
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "recorder = hydro_bringup.recorder:main",
            "composed = hydro_bringup.composed:main",
            "driver_watch = hydro_bringup.driver_watch:main",
            "fault_bench = hydro_bringup.fault_bench:main",
            "wire_bench = hydro_bringup.wire_bench:main",
            "robot_state = hydro_bringup.robot_state:main",
            "live = hydro_bringup.live:main",
        ],
    },
)
