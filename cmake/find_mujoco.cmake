# MuJoCo (libmujoco-dev 2.2.2) as mujoco::mujoco, for the main build and the fuzz project.
# Debian's mujoco config names /usr/include/libqhull_r/, which libmujoco-dev does not
# install (nor need: MuJoCo's headers do not include qhull's): drop it.
find_package(mujoco 2.2 REQUIRED CONFIG)
get_target_property(_mujoco_includes mujoco::mujoco INTERFACE_INCLUDE_DIRECTORIES)
list(FILTER _mujoco_includes EXCLUDE REGEX "qhull")
set_target_properties(mujoco::mujoco PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_mujoco_includes}")
