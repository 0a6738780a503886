import pytest


@pytest.fixture
def client():
    from robots.trial import bullet_client
    c = bullet_client()
    yield c
    c.disconnect()
