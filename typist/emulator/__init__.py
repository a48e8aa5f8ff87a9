"""The ROBOTIS framework emulator (typist.emulator.framework): the real robot's ROS 1 interface over the
PyBullet THORMANG3, for testing the real-robot driver end to end. Run: python -m typist.emulator --help"""
