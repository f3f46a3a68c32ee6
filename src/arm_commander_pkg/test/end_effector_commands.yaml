# The end-effector commands of the contract suite (commander_contract_eef.py): both runners add
# them to config/robots/ur10_camera.yaml's (the in-process one to the robot config's data, the
# rostest as the commander node's ~end_effector_commands parameter).
suction:
  states:
    "on": [{fun: 1, pin: 0, state: 1.0}]
    "off": [{fun: 1, pin: 0, state: 0.0}]
  sensors:
    held: {digital_in: 0}
gripper:
  states:
    close: [{fun: 1, pin: 1, state: 1.0}, {fun: 1, pin: 2, state: 0.0}]
    open: [{fun: 1, pin: 1, state: 0.0}, {fun: 1, pin: 2, state: 1.0}]
    # ur_robot_driver (and the sim) refuse flags: the digital output set before must be undone.
    faulty: [{fun: 1, pin: 1, state: 1.0}, {fun: 2, pin: 0, state: 1.0}]
  sensors:
    closed: {digital_in: 1}
