name: x
model: {name: rov}
model: {name: rov}
