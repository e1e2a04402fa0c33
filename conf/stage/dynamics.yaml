# the tip's response to a cable step under the hung 30 g: MuJoCo (hung, rigid) and the twin
name: dynamics
