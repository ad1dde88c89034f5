"""A worker that answers every EvaluateDesigns request with an error, as a broken one would."""

import rclpy
from rclpy.executors import ExternalShutdownException
from servobot_msgs.srv import EvaluateDesigns


def answer(request, response):
    response.result = EvaluateDesigns.Response.RESULT_INTERNAL_ERROR
    response.success = False
    response.message = 'this worker always fails (test helper)'
    return response


def main():
    rclpy.init()
    node = rclpy.create_node('failing_worker')
    node.create_service(EvaluateDesigns, '~/evaluate_designs', answer)
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
