# SPDX-License-Identifier: BSD-3-Clause
# Python stream client, fake sender and hcview: test_clients.py (python3 standard library;
# the plot tests skip when hcview's interpreter lacks matplotlib), one ctest entry per test
# (clients_<Class>.<test>, e.g. clients_Codec.test_pose_vector_encodes_to_the_hex). Needs
# no compiled target.
parakin_add_python_tests(${CMAKE_CURRENT_SOURCE_DIR}/test_clients.py clients_ clients 120)
