# A program outside the tree, built against the installed package (used by the installed_package test).
cmake_minimum_required(VERSION 3.16)
project(linkage_consumer C)
find_package(linkage 0.1 REQUIRED)
add_executable(consumer consumer.c)
target_link_libraries(consumer PRIVATE linkage::linkage)
add_executable(consumer_static consumer.c)
target_link_libraries(consumer_static PRIVATE linkage::linkage_static)
