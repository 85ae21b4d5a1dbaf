# SPDX-License-Identifier: GPL-3.0-or-later
"""Files in and out: each kind of file has one reader and one writer here.

In: BVH (``bvh``), ASF/AMC (``asf_amc``), anchor files (``anchor_file``) and motion databases
(``database``); ``rig/motion_files.py`` picks the reader for a motion file and maps it onto the
canonical skeleton, so this folder only reads and writes. Out: BVH (``bvh_export``), anchor files
and databases, written atomically.
"""
