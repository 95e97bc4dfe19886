"""Running a case: the one-process loop and its links, the node pipeline's launcher."""
