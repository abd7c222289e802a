# Poster /objmod/objects: every object model of the world.
std_msgs/Header header
ObjectModel[] objects
