"""ROS 2 launch file for users with a ROS 2 installation:

    ros2 launch launch_scripts/uav_aoi_planner.launch.py namespace:=/uav3 strategy:=exact
    ros2 launch launch_scripts/uav_aoi_planner.launch.py namespace:=/fleet fleet:="[uav1, uav2]"

Runs the Rust binary (build it first with `cargo build --release`) with the parameter file of
this repository; set `binary:=` if it lives elsewhere.
"""
import os

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, ExecuteProcess
from launch.substitutions import LaunchConfiguration

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def generate_launch_description():
    args = [
        DeclareLaunchArgument("namespace", default_value="/uav"),
        DeclareLaunchArgument("strategy", default_value="reconstruct"),
        # UAV names for a fleet planner (`docs/FLEET.md`); [] plans for one UAV.
        DeclareLaunchArgument("fleet", default_value="[]"),
        DeclareLaunchArgument("params_file", default_value=os.path.join(ROOT, "config", "uav_aoi_planner.yaml")),
        DeclareLaunchArgument("binary", default_value=os.path.join(ROOT, "target", "release", "uav-aoi-planner")),
    ]
    node = ExecuteProcess(
        cmd=[
            LaunchConfiguration("binary"), "node", "--ros-args",
            "--params-file", LaunchConfiguration("params_file"),
            "-r", ["__ns:=", LaunchConfiguration("namespace")],
            "-p", ["strategy:=", LaunchConfiguration("strategy")],
            "-p", ["fleet:=", LaunchConfiguration("fleet")],
        ],
        output="screen",
        sigterm_timeout="10",
    )
    return LaunchDescription(args + [node])
