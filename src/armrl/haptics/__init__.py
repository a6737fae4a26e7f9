"""The haptic device and the people who use it: PHANToM kinematics and a simulated subject."""
