fn main() {} // placeholder so the workspace loads; the planner engineer replaces it
