"""The robot's own collision shapes, for tests that the two arms never touch."""
from typist.drivers._pybullet import p
from typist.robot_model import load_robot

MODEL = load_robot()


class ArmClearance:
    """The robot's collision shapes (forearms, hands, fingers) in a PyBullet instance of its own:
    the smallest distance between anything of the left arm and anything of the right."""

    def __init__(self):
        self.client = p.connect(p.DIRECT)
        self.robot = p.loadURDF(str(MODEL.urdf), useFixedBase=True, physicsClientId=self.client)
        self.index, self.side = {}, {}
        for i in range(p.getNumJoints(self.robot, physicsClientId=self.client)):
            info = p.getJointInfo(self.robot, i, physicsClientId=self.client)
            self.index[info[1].decode()] = i
            link = info[12].decode()
            if link[:2] in ("l_", "r_"):
                self.side[i] = link[0]

    def distance(self, q):
        for name, value in q.items():
            p.resetJointState(self.robot, self.index[name], value, physicsClientId=self.client)
        p.performCollisionDetection(physicsClientId=self.client)
        pts = p.getClosestPoints(self.robot, self.robot, 0.05, physicsClientId=self.client)
        d = [c[8] for c in pts if self.side.get(c[3]) == "l" and self.side.get(c[4]) == "r"]
        return min(d, default=0.05)
