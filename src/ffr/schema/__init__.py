"""The one description of every key of the scenario files and the model files.

``keys`` defines a key (type, unit, range, default, description) and how a value of it is
checked; ``scenario`` and ``model`` list the keys of each file; ``yaml_files`` reads the files as
ROS 2 reads parameter files; ``reference`` writes the docs' key reference from the tables.
Pure Python (no numpy): the ROS nodes and the run scripts import it cheaply.
"""
