"""What the members and joints are made of: cross-sections, materials, Timoshenko member compliance,
polygonal sections, ball-screw actuators and joint bearings."""
