#!/usr/bin/env python3
"""Tycho ArUco analysis: detection rate of each tag per camera from recorded bags, with figures, CSV and
a ranking (rosrun tycho_aruco aruco_analysis.py [BAG_DIR] [--output DIR] [--cameras ...]; --help)."""
import sys

from tycho_aruco.analysis import main

if __name__ == '__main__':
    sys.exit(main())
